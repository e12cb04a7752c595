// The C runtime glue between Reset_Handler and main (see src/startup.S).
//
// Two runtimes, chosen per image:
//   minimal  no libc I/O: constructors, argc/argv from the semihosting
//            command line, exit code through semihosting::exit. No heap:
//            anything that calls malloc fails to link (no _sbrk).
//   rdimon   newlib with the semihosting syscalls of librdimon (stdio,
//            fopen on host files); the heap is the linker script's region.
//
// Either way the command line is split at spaces: an argument cannot
// contain one (QEMU joins its `arg=` values with spaces).
#pragma once

#include <cstddef>

extern "C" {
// Called from Reset_Handler; returns argc, leaves argv in adp_runtime_argv.
int adp_runtime_init() noexcept;
extern char** adp_runtime_argv;
// Ends the program with main's result; does not return.
[[noreturn]] void adp_runtime_exit(int code) noexcept;
}

namespace adp::hal::cortex_m::runtime {

constexpr int kMaxArgs = 24;
constexpr std::size_t kCommandLineBytes = 512;

// Runs .preinit_array and .init_array (static constructors).
void run_constructors() noexcept;
// Reads the semihosting command line and splits it; returns argc (0 if the
// host gives none) and sets adp_runtime_argv.
int load_arguments() noexcept;
// Splits text in place at spaces and tabs into at most max_args words;
// argv[argc] is nullptr. Returns argc.
int split_arguments(char* text, char** argv, int max_args) noexcept;

}  // namespace adp::hal::cortex_m::runtime

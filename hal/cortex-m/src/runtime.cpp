#include "adp/hal/cortex_m/runtime.hpp"

#include "adp/hal/cortex_m/semihosting.hpp"

extern "C" {
using InitFunction = void (*)();
extern InitFunction __preinit_array_start[];
extern InitFunction __preinit_array_end[];
extern InitFunction __init_array_start[];
extern InitFunction __init_array_end[];

char** adp_runtime_argv = nullptr;
// Static objects with destructors register them here; a firmware image
// never returns from main, so they are never run.
void* __dso_handle = nullptr;
}

namespace adp::hal::cortex_m::runtime {

namespace {
char g_command_line[kCommandLineBytes];
char* g_argv[kMaxArgs + 1];
}  // namespace

void run_constructors() noexcept {
  for (InitFunction* f = __preinit_array_start; f != __preinit_array_end; ++f) (*f)();
  for (InitFunction* f = __init_array_start; f != __init_array_end; ++f) (*f)();
}

int split_arguments(char* text, char** argv, int max_args) noexcept {
  int argc = 0;
  char* p = text;
  while (*p != '\0' && argc < max_args) {
    while (*p == ' ' || *p == '\t') *p++ = '\0';
    if (*p == '\0') break;
    argv[argc++] = p;
    while (*p != '\0' && *p != ' ' && *p != '\t') ++p;
  }
  argv[argc] = nullptr;
  return argc;
}

int load_arguments() noexcept {
  adp_runtime_argv = g_argv;
  g_argv[0] = nullptr;
  if (semihosting::command_line(g_command_line, sizeof g_command_line) < 0) return 0;
  return split_arguments(g_command_line, g_argv, kMaxArgs);
}

}  // namespace adp::hal::cortex_m::runtime

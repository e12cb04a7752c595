// A library that breaks every rule tools/target-checks enforces, one kind
// of reference each, so the test can see the script catch them.
#include <cmath>
#include <cstdlib>

namespace adp_probe {
volatile double g_double = 1.0;
volatile float g_float = 1.0f;
}  // namespace adp_probe

extern "C" double adp_probe_double_divide(double a, double b) { return a / b; }
extern "C" void* adp_probe_heap() { return std::malloc(16); }
extern "C" void* adp_probe_new() { return new int(3); }
extern "C" float adp_probe_libm(float x) { return tanhf(x) + expf(x); }
// A soft-float helper called directly (with its AEABI base-standard calling
// convention): allowed without an FPU, forbidden in a library built for one.
extern "C" __attribute__((pcs("aapcs"))) float __aeabi_fmul(float, float);
extern "C" float adp_probe_soft_float(float a, float b) { return __aeabi_fmul(a, b); }

// Link shims that keep the module loadable on older glibc (Linux x86-64 only; everything here is
// local to the module, exports.map). The wheel is built on Debian 12 (glibc 2.36); without these,
// three symbols would raise its manylinux tag above what its vendored libraries need (2.34):
//   arc4random (2.36)  referenced by the static libstdc++'s std::random_device; defined here on
//                      getrandom (2.25), the same kernel source glibc's arc4random draws from
//   hypot (2.35)       the 2.35 version only dropped the SVID errno wrapper; the 2.2.5 one returns
//                      the same values (CMake links with -Wl,--wrap=hypot to route calls here)
// (_dl_find_object, 2.35, came from static libgcc: the module links the system's libgcc_s instead.)
#include <cerrno>
#include <cstdint>
#include <cstdlib>  // defines __GLIBC__ where glibc is the C library

#if defined(__linux__) && defined(__GLIBC__) && defined(__x86_64__)
#include <sys/random.h>

extern "C" {

uint32_t arc4random(void) noexcept {
  uint32_t value = 0;
  unsigned char* p = reinterpret_cast<unsigned char*>(&value);
  std::size_t got = 0;
  while (got < sizeof value) {
    const ssize_t n = getrandom(p + got, sizeof value - got, 0);
    if (n > 0) {
      got += std::size_t(n);
    } else if (n < 0 && errno != EINTR) {
      std::abort();  // as glibc's arc4random does when the kernel has no randomness to give
    }
  }
  return value;
}

double brdfmix_hypot_glibc_2_2_5(double, double);
__asm__(".symver brdfmix_hypot_glibc_2_2_5,hypot@GLIBC_2.2.5");
double __wrap_hypot(double x, double y) { return brdfmix_hypot_glibc_2_2_5(x, y); }

}  // extern "C"
#endif

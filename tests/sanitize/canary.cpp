// A program with one deliberate defect per sanitizer, built only with STRATA_SANITIZE: the
// sanitizer run (run_sanitizers.sh) first checks that each defect is reported into its report
// folder, so a run that finds nothing has shown that it would have found these.
//   sanitizer_canary heap   reads one element past a heap array (AddressSanitizer)
//   sanitizer_canary int    overflows a signed int (UndefinedBehaviorSanitizer)
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: sanitizer_canary heap|int\n");
    return 2;
  }
  // The sizes and values come from the command line so the compiler cannot fold the defects away.
  const int n = static_cast<int>(std::strlen(argv[1]));
  if (std::strcmp(argv[1], "heap") == 0) {
    std::vector<int> v(static_cast<std::size_t>(n), 1);
    const int* p = v.data();
    std::printf("%d\n", p[n]);
    return 0;
  }
  if (std::strcmp(argv[1], "int") == 0) {
    int big = 2147483647 - n + 3;  // INT_MAX - 3 + 3
    big += n;                      // past INT_MAX
    std::printf("%d\n", big);
    return 0;
  }
  std::fprintf(stderr, "sanitizer_canary: unknown defect '%s'\n", argv[1]);
  return 2;
}

# Sourced by run_fuzz.sh and tests/sanitize/run_sanitized_subset.sh: configure_clang_project ROOT
# BUILD checks for clang and configures the tests/fuzz project (all of Strata built with clang,
# AddressSanitizer + UndefinedBehaviorSanitizer) in BUILD, once; the callers build their targets.
configure_clang_project() {
  local root="$1" build="$2"
  if ! command -v clang++ > /dev/null; then
    echo "error: clang++ not found (Debian packages clang and libclang-rt-14-dev; tools/setup.sh installs them)" >&2
    exit 1
  fi
  mkdir -p "$build"
  if [ ! -f "$build/CMakeCache.txt" ]; then
    cmake -S "$root/tests/fuzz" -B "$build" -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
      > "$build/configure.log" 2>&1 || { cat "$build/configure.log" >&2; exit 1; }
  fi
}

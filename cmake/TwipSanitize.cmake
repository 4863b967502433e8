# The sanitized build (scripts/build.sh --sanitize, build-sanitize/): every
# target with AddressSanitizer and UndefinedBehaviorSanitizer, and with clang
# the libFuzzer harnesses of fuzz/ (docs/reliability.md).
#   TWIP_SANITIZE  ASan + UBSan everywhere (UBSan findings abort, like ASan's)
#   TWIP_FUZZ      the harnesses; on by default in a sanitized clang build
option(TWIP_SANITIZE "Build every target with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(TWIP_SANITIZE AND CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  set(_twip_fuzz_default ON)
else()
  set(_twip_fuzz_default OFF)
endif()
option(TWIP_FUZZ "Build the libFuzzer harnesses of fuzz/ (needs clang and TWIP_SANITIZE)"
       ${_twip_fuzz_default})

if(TWIP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TWIP_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang" OR NOT TWIP_SANITIZE)
    message(FATAL_ERROR "TWIP_FUZZ needs clang and TWIP_SANITIZE=ON: configure with "
                        "scripts/build.sh --sanitize (scripts/bootstrap.sh installs clang)")
  endif()
  # Coverage for libFuzzer in every library the harnesses reach; only the
  # harnesses link the fuzzer's main (fuzz/CMakeLists.txt).
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

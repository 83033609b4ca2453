# Build-tree-only flags: warnings, sanitizers, -march=native. They reach the project's own targets
# through $<BUILD_INTERFACE:...>, never an installed package's consumers.
add_library(atlas_warnings INTERFACE)
target_compile_options(atlas_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-sign-compare)
if(ATLAS_WARNINGS_AS_ERRORS)
  target_compile_options(atlas_warnings INTERFACE -Werror)
endif()

add_library(atlas_build_flags INTERFACE)
# No products fused into sums by contraction: GCC's C++ default, -ffp-contract=fast, fuses a * b + c
# wherever the target has FMA (-march=native, x86-64-v3, aarch64), so the numbers would depend on
# the CPU a build targets. Off, every build computes the default x86-64 build's numbers, which the
# kernels' AVX2 clones rely on (docs/geodesics.md, change 7). Nothing changes where there is no FMA.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(atlas_build_flags INTERFACE -ffp-contract=off)
endif()
if(ATLAS_SANITIZE)
  target_compile_options(atlas_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(atlas_build_flags INTERFACE -fsanitize=address,undefined)
endif()
if(ATLAS_NATIVE)
  target_compile_options(atlas_build_flags INTERFACE -march=native)
endif()

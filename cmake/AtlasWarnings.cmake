# Build-tree-only flags: warnings, sanitizers, -march=native. They reach the project's own targets
# through $<BUILD_INTERFACE:...>, never an installed package's consumers.
add_library(atlas_warnings INTERFACE)
target_compile_options(atlas_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-sign-compare)
if(ATLAS_WARNINGS_AS_ERRORS)
  target_compile_options(atlas_warnings INTERFACE -Werror)
endif()

add_library(atlas_build_flags INTERFACE)
if(ATLAS_SANITIZE)
  target_compile_options(atlas_build_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                     -fno-sanitize-recover=undefined)
  target_link_options(atlas_build_flags INTERFACE -fsanitize=address,undefined)
endif()
if(ATLAS_NATIVE)
  target_compile_options(atlas_build_flags INTERFACE -march=native)
endif()

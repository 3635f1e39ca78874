# Include roots that make the layering a compile-time fact (docs/design.md, "Layers").
#
# Every library includes its headers as "<prefix>/name.h" (base/, planner/, sim/, pipeline/).
# A library gets two generated include roots in the build tree:
#   include/<prefix>/<prefix>/name.h   one link per PUBLIC header of the library's folder; PUBLIC,
#                                      so a target sees exactly the public headers of the libraries
#                                      it links, and nothing of the layers above it;
#   private/<prefix>/<prefix>          a link to the whole folder, PRIVATE: the library's own sources
#                                      also reach its private headers.
# So `#include "planner/align.h"` in sim/ fails to compile ("No such file or directory"): sim does
# not link planner. tests/layering/ checks that it does.

# graspsim_include_roots(<target> <prefix> [PRIVATE_HEADERS h...] [UNINSTALLED_HEADERS h...])
# UNINSTALLED_HEADERS are public inside the build (the layers above see them) but not installed:
# graspsim's own helpers whose types belong to a private dependency (yaml-cpp).
function(graspsim_include_roots target prefix)
  cmake_parse_arguments(ARG "" "" "PRIVATE_HEADERS;UNINSTALLED_HEADERS" ${ARGN})
  set(public_root ${PROJECT_BINARY_DIR}/include/${prefix})
  set(private_root ${PROJECT_BINARY_DIR}/private/${prefix})
  file(REMOVE_RECURSE ${public_root} ${private_root})
  file(MAKE_DIRECTORY ${public_root}/${prefix} ${private_root})
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
  foreach(h ${headers})
    get_filename_component(name ${h} NAME)
    if(name IN_LIST ARG_PRIVATE_HEADERS OR name MATCHES "_internal\\.h$")
      continue()
    endif()
    file(CREATE_LINK ${h} ${public_root}/${prefix}/${name} SYMBOLIC)
    if(NOT name IN_LIST ARG_UNINSTALLED_HEADERS)
      list(APPEND public_headers ${h})
    endif()
  endforeach()
  # installed as include/graspsim/<prefix>/name.h (cmake/Install.cmake)
  set_property(TARGET ${target} PROPERTY GRASPSIM_PUBLIC_HEADERS ${public_headers})
  set_property(TARGET ${target} PROPERTY GRASPSIM_HEADER_PREFIX ${prefix})
  file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR} ${private_root}/${prefix} SYMBOLIC)
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${public_root}> $<INSTALL_INTERFACE:include/graspsim>
                                     PRIVATE ${private_root})
endfunction()

# vsfix_add_module(NAME [SOURCES ...] [PUBLIC_DEPS ...] [PRIVATE_DEPS ...])
# One folder = one library target vsfix_<NAME> with alias vsfix::<NAME>; public headers live in
# <folder>/include/vsfix/<NAME>/, sources and private headers in <folder>/src/. A module without
# sources yet is an INTERFACE target that only carries its allowed dependencies.
function(vsfix_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  set(target vsfix_${name})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target}
      PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
    target_link_libraries(${target} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
    target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
  else()
    add_library(${target} INTERFACE)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/include)
      target_include_directories(${target} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    endif()
    target_link_libraries(${target} INTERFACE ${ARG_PUBLIC_DEPS})
  endif()
  add_library(vsfix::${name} ALIAS ${target})
endfunction()

# The lexfilter MeshLab filter plugin, built for one host per build tree:
#
#   cmake -S meshlab_plugin -B build/plugin-2020.09 -DHOST=2020.09   # Debian's MeshLab (float)
#   cmake -S meshlab_plugin -B build/plugin-2025.07 -DHOST=2025.07   # PyMeshLab 2025.7 (double)
#   cmake --build build/plugin-<host>
#
# MeshLab's headers (src/common, vcglib) come from Debian's source packages
# (fetch_headers.sh, run at configure time into build/meshlab-headers/);
# the plugin links the host's own libmeshlab-common.so. See README.md.
cmake_minimum_required(VERSION 3.16)
project(lexfilter_meshlab_plugin LANGUAGES CXX)

set(HOST "" CACHE STRING "MeshLab host to build for: 2020.09 (Debian bookworm) or 2025.07 (PyMeshLab 2025.7)")
set_property(CACHE HOST PROPERTY STRINGS 2020.09 2025.07)
option(LEXFILTER_ENGINE_TEST_DOUBLE
       "Also build lexfilter_plugin_test_double: the plugin on a stand-in reconstruct_closed (tests only, never installed)" OFF)
get_filename_component(REPO_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/.." ABSOLUTE)
set(MESHLAB_HEADERS_CACHE "${REPO_ROOT}/build/meshlab-headers" CACHE PATH
    "Where fetch_headers.sh unpacks MeshLab's headers")

find_package(Python3 REQUIRED COMPONENTS Interpreter)
if(HOST STREQUAL "2020.09")
  set(MESHLAB_VERSION 2020.09)
  set(MESHLAB_SCALAR float)
  set(HOST_DEFINE LEXFILTER_HOST_2020)
  set(MESHLAB_LIB_DIR "/usr/lib/x86_64-linux-gnu/meshlab" CACHE PATH "Directory of Debian's libmeshlab-common.so")
  set(PLUGIN_INSTALL_DIR "${MESHLAB_LIB_DIR}/plugins" CACHE PATH "Where Debian's meshlab loads plugins from")
elseif(HOST STREQUAL "2025.07")
  # PyMeshLab compares the first 6 characters of the version and the scalar
  set(MESHLAB_VERSION 2025.07d)
  set(MESHLAB_SCALAR double)
  set(HOST_DEFINE LEXFILTER_HOST_2025)
  execute_process(
    COMMAND "${Python3_EXECUTABLE}" -c "import importlib.util, os; print(os.path.join(os.path.dirname(importlib.util.find_spec('pymeshlab').origin), 'lib'))"
    OUTPUT_VARIABLE _pymeshlab_lib OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "HOST=2025.07 needs pymeshlab 2025.7 importable by ${Python3_EXECUTABLE} (pip install pymeshlab==2025.7)")
  endif()
  set(MESHLAB_LIB_DIR "${_pymeshlab_lib}" CACHE PATH "pymeshlab/lib: the wheel's libmeshlab-common.so")
  set(PLUGIN_INSTALL_DIR "${MESHLAB_LIB_DIR}/plugins" CACHE PATH "pymeshlab/lib/plugins: loaded at import pymeshlab")
else()
  message(FATAL_ERROR "set -DHOST=2020.09 (Debian's MeshLab) or -DHOST=2025.07 (PyMeshLab 2025.7); got '${HOST}'")
endif()

find_library(MESHLAB_COMMON meshlab-common PATHS "${MESHLAB_LIB_DIR}" NO_DEFAULT_PATH)
if(NOT MESHLAB_COMMON)
  message(FATAL_ERROR "libmeshlab-common.so not found in ${MESHLAB_LIB_DIR} (host ${HOST})")
endif()

# MeshLab's headers, from Debian's source package of the host's version
set(MESHLAB_INCLUDE "${MESHLAB_HEADERS_CACHE}/${HOST}")
if(NOT EXISTS "${MESHLAB_INCLUDE}/.complete")
  execute_process(COMMAND sh "${CMAKE_CURRENT_SOURCE_DIR}/fetch_headers.sh" ${HOST} "${MESHLAB_HEADERS_CACHE}"
                  RESULT_VARIABLE _rc)
  if(NOT _rc EQUAL 0)
    message(FATAL_ERROR "fetch_headers.sh ${HOST} failed: MeshLab's headers are needed (see meshlab_plugin/README.md)")
  endif()
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)   # -fPIC: a module loaded by dlopen
set(CMAKE_AUTOMOC ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Qt5 REQUIRED COMPONENTS Core Gui Widgets OpenGL Xml)
find_package(CGAL REQUIRED)
# TBB (CGAL's parallel insertion), as setup.py builds the Python engine. Off
# by default for 2025.07: the wheel bundles its own libtbb.so.12 (oneTBB
# 2021.5), older than Debian's 2021.8 headers, and one libtbb ends up mapped.
if(HOST STREQUAL "2020.09")
  set(_tbb_default ON)
else()
  set(_tbb_default OFF)
endif()
option(LEXFILTER_WITH_TBB "Link the engine with TBB (CGAL_LINKED_WITH_TBB)" ${_tbb_default})
if(LEXFILTER_WITH_TBB)
  find_package(TBB QUIET)
  if(NOT TBB_FOUND)
    message(STATUS "TBB not found: the engine is built without it (apt-get install libtbb-dev)")
    set(LEXFILTER_WITH_TBB OFF)
  endif()
endif()
find_path(GLEW_INCLUDE GL/glew.h)
find_path(EIGEN_INCLUDE Eigen/Core PATH_SUFFIXES eigen3)
if(NOT GLEW_INCLUDE OR NOT EIGEN_INCLUDE)
  message(FATAL_ERROR "MeshLab's headers need GL/glew.h and Eigen: apt-get install libglew-dev libeigen3-dev")
endif()

# plugin_manifest.json -> manifest_generated.h, regenerated when either changes
set(MANIFEST "${REPO_ROOT}/plugin_manifest.json")
set(MANIFEST_HEADER "${CMAKE_CURRENT_BINARY_DIR}/generated/manifest_generated.h")
add_custom_command(
  OUTPUT "${MANIFEST_HEADER}"
  COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/gen_manifest_header.py" "${MANIFEST}" "${MANIFEST_HEADER}"
  DEPENDS "${MANIFEST}" "${CMAKE_CURRENT_SOURCE_DIR}/gen_manifest_header.py"
  COMMENT "Generating manifest_generated.h from plugin_manifest.json")
add_custom_target(lexfilter_manifest_header DEPENDS "${MANIFEST_HEADER}")

file(READ "${REPO_ROOT}/lexfilter/__init__.py" _init)
string(REGEX MATCH "__version__ = \"([^\"]+)\"" _ "${_init}")
set(LEXFILTER_VERSION "${CMAKE_MATCH_1}")

# The adapter, compiled once per plugin target below
function(lexfilter_plugin target)
  add_library(${target} MODULE
    "${CMAKE_CURRENT_SOURCE_DIR}/filter_lexfilter.cpp"
    "${CMAKE_CURRENT_SOURCE_DIR}/filter_lexfilter.h"
    "${CMAKE_CURRENT_SOURCE_DIR}/compat.h"
    ${ARGN})
  add_dependencies(${target} lexfilter_manifest_header)
  target_compile_definitions(${target} PRIVATE
    ${HOST_DEFINE} MESHLAB_VERSION=${MESHLAB_VERSION} MESHLAB_SCALAR=${MESHLAB_SCALAR}
    LEXFILTER_VERSION="${LEXFILTER_VERSION}" NDEBUG CGAL_NDEBUG)
  # as setup.py builds the Python engine: no fused multiply-add, so that the
  # triangle order rounds bit for bit as the Python API's does
  target_compile_options(${target} PRIVATE -ffp-contract=off)
  # the native open patch needs the engine's implementation, not only its
  # header (a module links with undefined symbols: the host would fail at run time)
  if(EXISTS "${REPO_ROOT}/engine/src/open.cpp")
    target_compile_definitions(${target} PRIVATE LEXFILTER_ENGINE_HAS_OPEN)
  endif()
  target_include_directories(${target} PRIVATE
    "${CMAKE_CURRENT_SOURCE_DIR}" "${CMAKE_CURRENT_BINARY_DIR}/generated" "${REPO_ROOT}/engine/include"
    "${MESHLAB_INCLUDE}" "${MESHLAB_INCLUDE}/vcglib" "${EIGEN_INCLUDE}" "${GLEW_INCLUDE}")
  target_link_libraries(${target} PRIVATE "${MESHLAB_COMMON}" CGAL::CGAL
    Qt5::Core Qt5::Gui Qt5::Widgets Qt5::OpenGL Qt5::Xml)
  if(LEXFILTER_WITH_TBB)
    target_compile_definitions(${target} PRIVATE CGAL_LINKED_WITH_TBB)
    target_link_libraries(${target} PRIVATE TBB::tbb TBB::tbbmalloc)
  endif()
  # the host has libmeshlab-common.so loaded already: no RUNPATH into the build tree
  set_target_properties(${target} PROPERTIES SKIP_BUILD_RPATH ON OUTPUT_NAME ${target})
endfunction()

file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS "${REPO_ROOT}/engine/src/*.cpp")
if(EXISTS "${REPO_ROOT}/engine/src/closed.cpp")
  # libfilter_lexfilter.so, MeshLab's naming for filter plugins
  lexfilter_plugin(filter_lexfilter ${ENGINE_SOURCES})
  install(TARGETS filter_lexfilter LIBRARY DESTINATION "${PLUGIN_INSTALL_DIR}")
else()
  message(STATUS "engine/src/closed.cpp is missing: no filter_lexfilter target (the engine's "
                 "reconstruct_closed is needed); -DLEXFILTER_ENGINE_TEST_DOUBLE=ON builds the test plugin")
endif()

if(LEXFILTER_ENGINE_TEST_DOUBLE)
  # the same adapter on a stand-in reconstruct_closed, for tests of loading,
  # registration, parameters and errors; not installed
  # (seeds.cpp holds ClosedComplex's seed sources: it goes with closed.cpp)
  list(FILTER ENGINE_SOURCES EXCLUDE REGEX "/(closed|seeds)\\.cpp$")
  lexfilter_plugin(filter_lexfilter_test_double ${ENGINE_SOURCES}
                   "${CMAKE_CURRENT_SOURCE_DIR}/tests/engine_test_double.cpp")
endif()

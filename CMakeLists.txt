# masslab: weak-form finite volumes, strong-form differences and SPH for rho_t + div(rho u) = 0.
cmake_minimum_required(VERSION 3.25)
project(masslab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# One RPATH for the build tree and the installed programs: the directories of the libraries linked from outside
# the system's default ones (Debian's Open MPI). Left to itself CMake pads the build tree's RPATH with an empty
# entry for the install step to rewrite, and the dynamic loader reads an empty entry as the current directory:
# build/masslab looked for its libraries in whatever folder it was started from.
set(CMAKE_BUILD_WITH_INSTALL_RPATH ON)
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MASSLAB_WERROR "Treat warnings as errors" OFF)
option(MASSLAB_BUILD_TESTS "Build the Catch2 tests" ON)
option(MASSLAB_NATIVE "Tune for the build machine (-march=native)" ON)
option(MASSLAB_MPI "Distributed finite volumes on MPI ranks, where CMake finds MPI" ON)
option(MASSLAB_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(MASSLAB_SANITIZE)
  # Every target, compile and link; undefined behaviour aborts instead of printing and going on. GCC leaves
  # float-cast-overflow (a double out of an int's range converted to int) out of "undefined": named here.
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined,float-cast-overflow)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()

add_library(masslab_warnings INTERFACE)
# -Wno-maybe-uninitialized: GCC 12 false positives inside its own AVX-512 intrinsics headers when Eigen inlines them.
target_compile_options(masslab_warnings INTERFACE -Wall -Wextra -Wpedantic -Wno-maybe-uninitialized $<$<BOOL:${MASSLAB_WERROR}>:-Werror>)
# GCC before 13 also says "'__Y' is used uninitialized" (-Wuninitialized) of the `__Y = __Y` placeholder of
# its AVX-512 intrinsics (GCC bug 105593) when Eigen's AVX-512 complex packets are inlined at -O1 (the
# sanitizer build); seen with -march=native on an AVX-512 host. Only there is the warning turned off.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  include(CheckCXXSourceCompiles)
  if(MASSLAB_NATIVE)
    set(CMAKE_REQUIRED_FLAGS "-march=native")
  else()
    set(CMAKE_REQUIRED_FLAGS "")
  endif()
  check_cxx_source_compiles("#ifndef __AVX512F__
#error no AVX-512
#endif
int main() { return 0; }" MASSLAB_TARGET_AVX512)
  unset(CMAKE_REQUIRED_FLAGS)
  if(MASSLAB_TARGET_AVX512)
    target_compile_options(masslab_warnings INTERFACE -Wno-uninitialized)
  endif()
endif()
add_library(masslab_tuning INTERFACE)
if(MASSLAB_NATIVE)
  target_compile_options(masslab_tuning INTERFACE -march=native)
endif()
# No fused multiply-add contraction: vectorised and scalar paths of one loop, and sweeps along x, y and z, must
# round identically so that results are bit-reproducible (sparse vs dense, axis vs axis, any thread count).
target_compile_options(masslab_tuning INTERFACE -ffp-contract=off)
install(TARGETS masslab_warnings masslab_tuning EXPORT masslabTargets)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS arkode cvode nvecserial)
find_package(GSL 2.7 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(muparser REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS CXX)
if(MASSLAB_MPI)
  # Open MPI from Debian (libsundials-dev pulls it in). Off or not found: one process, every test as before.
  find_package(MPI COMPONENTS C CXX)
endif()
set(MASSLAB_HAVE_MPI OFF)
if(MPI_CXX_FOUND)
  set(MASSLAB_HAVE_MPI ON)
  # ARKODE on a distributed state: SUNDIALS' MPIPlusX vector (in Debian's libsundials-dev).
  find_package(SUNDIALS 6.4 REQUIRED CONFIG COMPONENTS arkode cvode nvecserial nvecmpiplusx)
endif()

set(MASSLAB_CASES_DIR "${PROJECT_SOURCE_DIR}/cases")

# The OpenMP wait policy for the masslab executable, set by a library constructor before libgomp reads it
# (compare/openmp_policy_constructor.cpp; linked last into masslab by compare/CMakeLists.txt, and so defined
# outside that directory, whose link lines end with it).
add_library(masslab_openmp_policy SHARED compare/openmp_policy_constructor.cpp)
target_include_directories(masslab_openmp_policy PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(masslab_openmp_policy PRIVATE masslab_warnings)
set_target_properties(masslab_openmp_policy PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}
                                                       CXX_VISIBILITY_PRESET hidden)
install(TARGETS masslab_openmp_policy LIBRARY DESTINATION lib)

add_subdirectory(core)
add_subdirectory(fv)
add_subdirectory(sph)
add_subdirectory(compare)

if(MASSLAB_BUILD_TESTS)
  find_package(Catch2 2.13 REQUIRED CONFIG)
  enable_testing()
  add_subdirectory(tests)
endif()

# Package config so another project can find_package(masslab).
include(CMakePackageConfigHelpers)
set(MASSLAB_CMAKE_DIR lib/cmake/masslab)
install(EXPORT masslabTargets NAMESPACE masslab:: DESTINATION ${MASSLAB_CMAKE_DIR})
configure_package_config_file(masslabConfig.cmake.in ${PROJECT_BINARY_DIR}/masslabConfig.cmake
  INSTALL_DESTINATION ${MASSLAB_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/masslabConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/masslabConfig.cmake ${PROJECT_BINARY_DIR}/masslabConfigVersion.cmake
  DESTINATION ${MASSLAB_CMAKE_DIR})
install(DIRECTORY cases/ DESTINATION share/masslab/cases FILES_MATCHING PATTERN "*.toml" PATTERN "*.md")

# libFuzzer target for the case loader, a project of its own (never part of the default build):
#   cmake -S tests/fuzz -B build-fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14
#   ninja -C build-fuzz fuzz_case_loader        (or: tests/fuzz/run.sh SECONDS, which does both and runs it)
# The masslab libraries are built here with ASan + UBSan (MASSLAB_SANITIZE) and libFuzzer's coverage hooks.
cmake_minimum_required(VERSION 3.25)
project(masslab_fuzz LANGUAGES C CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14")
endif()
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g" CACHE STRING "" FORCE)
set(MASSLAB_SANITIZE ON CACHE BOOL "" FORCE)
set(MASSLAB_BUILD_TESTS OFF CACHE BOOL "" FORCE)
set(MASSLAB_WERROR OFF CACHE BOOL "" FORCE)
# Here and in the masslab tree below (which adds the same sanitizers through MASSLAB_SANITIZE).
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/../.. masslab EXCLUDE_FROM_ALL)

add_executable(fuzz_case_loader fuzz_case_loader.cpp)
target_link_libraries(fuzz_case_loader PRIVATE masslab_fv masslab_sph)
target_link_options(fuzz_case_loader PRIVATE -fsanitize=fuzzer)

cmake_minimum_required(VERSION 3.25)
project(sph VERSION 0.1.0 LANGUAGES C CXX)

# Release is the default: problems are run with the optimised build.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SPH_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SPH_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
# Off by default: the serial build needs no MPI. On, `sph run` under mpirun
# spreads a run over the ranks (src/parallel/).
option(SPH_MPI "Build with MPI (OpenMPI): runs spread over ranks" OFF)

# Every dependency comes from Debian's packages; nothing is downloaded.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(SPH_MPI)
  # Debian's OpenMPI flavour of HDF5 (libhdf5-openmpi-dev, installed beside
  # the serial one, which the default build keeps): snapshots are written by
  # every rank at once.
  set(HDF5_PREFER_PARALLEL TRUE)
endif()
find_package(HDF5 REQUIRED COMPONENTS C)
if(SPH_MPI AND NOT HDF5_IS_PARALLEL)
  message(FATAL_ERROR "SPH_MPI=ON needs the parallel HDF5 library (HDF5_IS_PARALLEL is false): "
                      "apt-get install libhdf5-openmpi-dev")
endif()
find_package(SUNDIALS 6.4 REQUIRED)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark QUIET)

add_compile_options(-Wall -Wextra -Wpedantic)
# Nothing reads errno after a maths call: without this, std::sqrt in a pair
# loop carries a branch to set it, and the loop does not vectorise. The
# results are unchanged.
add_compile_options(-fno-math-errno)
# No code here reads or traps on the floating-point exception flags: without
# this, GCC will not turn a comparison of doubles into a vector select (it
# might raise "invalid"), and the kernel's batch loop (Kernel::evaluate_batch)
# ran scalar with a branch per lane. It allows no reassociation; results move
# at round-off only (3e-14 after 36 steps of a 3D tube: the loops that now
# vectorise may fuse different multiply-adds), and stay bitwise the same on
# any thread count.
add_compile_options(-fno-trapping-math)
if(CMAKE_BUILD_TYPE STREQUAL "Release" AND SPH_NATIVE AND NOT SPH_SANITIZE)
  # GCC 12 reports false -Wmaybe-uninitialized inside Eigen's AVX-512
  # reductions (avx512fintrin.h); the warning stays on for other builds.
  add_compile_options(-march=native -Wno-maybe-uninitialized)
endif()
if(SPH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# The library: every module except the command line. Sources are listed by
# folder so that a new module needs no CMake edit.
file(GLOB_RECURSE SPH_LIBRARY_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
list(FILTER SPH_LIBRARY_SOURCES EXCLUDE REGEX "/src/app/")
add_library(sphlib STATIC ${SPH_LIBRARY_SOURCES})
target_include_directories(sphlib PUBLIC ${CMAKE_SOURCE_DIR}/include)
target_include_directories(sphlib SYSTEM PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(sphlib PUBLIC Eigen3::Eigen ${HDF5_C_LIBRARIES} SUNDIALS::arkode_shared
                                     SUNDIALS::nvecserial_shared tomlplusplus::tomlplusplus
                                     OpenMP::OpenMP_CXX)
if(SPH_MPI)
  find_package(MPI REQUIRED COMPONENTS CXX)
  target_link_libraries(sphlib PUBLIC MPI::MPI_CXX)
  target_compile_definitions(sphlib PUBLIC SPH_WITH_MPI)
endif()
target_compile_definitions(sphlib PUBLIC SPH_VERSION="${PROJECT_VERSION}"
                                         SPH_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Provenance (include/sph/provenance.hpp): the git revision is read at every
# build, the compiler flags at configure time.
set(SPH_GIT_REVISION_SOURCE ${CMAKE_BINARY_DIR}/generated/git_revision.cpp)
add_custom_target(sph_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUTPUT=${SPH_GIT_REVISION_SOURCE}
          -P ${CMAKE_SOURCE_DIR}/cmake/git_revision.cmake
  BYPRODUCTS ${SPH_GIT_REVISION_SOURCE}
  COMMENT "Reading the git revision")
target_sources(sphlib PRIVATE ${SPH_GIT_REVISION_SOURCE})
add_dependencies(sphlib sph_git_revision)
string(TOUPPER "${CMAKE_BUILD_TYPE}" SPH_BUILD_TYPE_UPPER)
get_directory_property(SPH_COMPILE_OPTIONS COMPILE_OPTIONS)
list(JOIN SPH_COMPILE_OPTIONS " " SPH_COMPILE_OPTIONS_TEXT)
string(STRIP "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${SPH_BUILD_TYPE_UPPER}} ${SPH_COMPILE_OPTIONS_TEXT} -std=c++${CMAKE_CXX_STANDARD}"
       SPH_CXX_FLAGS_TEXT)
set_source_files_properties(${CMAKE_SOURCE_DIR}/src/provenance.cpp PROPERTIES COMPILE_DEFINITIONS
  "SPH_BUILD_TYPE=\"${CMAKE_BUILD_TYPE}\";SPH_CXX_FLAGS=\"${SPH_CXX_FLAGS_TEXT}\"")

file(GLOB SPH_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_executable(sph ${SPH_APP_SOURCES})
target_link_libraries(sph PRIVATE sphlib CLI11::CLI11)

enable_testing()
add_subdirectory(tests)

file(GLOB SPH_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/bench/*.cpp)
if(benchmark_FOUND AND SPH_BENCH_SOURCES AND NOT SPH_SANITIZE)
  add_executable(sph-bench ${SPH_BENCH_SOURCES})
  target_link_libraries(sph-bench PRIVATE sphlib benchmark::benchmark)
endif()

# cmake --install build --prefix PREFIX: the program, its scenes and the
# tools. The paths are fixed relative to the binary (PREFIX/bin/sph finds
# PREFIX/share/sph/problems, see scene.cpp; the tools find PREFIX/bin/sph).
install(TARGETS sph RUNTIME DESTINATION bin)
install(DIRECTORY ${CMAKE_SOURCE_DIR}/problems/ DESTINATION share/sph/problems
        FILES_MATCHING PATTERN "*.toml")
install(DIRECTORY ${CMAKE_SOURCE_DIR}/docs/examples/ DESTINATION share/sph/examples
        FILES_MATCHING PATTERN "*.toml")
install(PROGRAMS tools/plot tools/accuracy_cost tools/sph_ascii.py DESTINATION share/sph/tools)
install(FILES tools/plot_run.py tools/sph_maps.py tools/sph_paths.py tools/sph_yt.py
              tools/accuracy_cost.py DESTINATION share/sph/tools)
install(FILES README.md LICENSE CITATION.cff DESTINATION share/doc/sph)

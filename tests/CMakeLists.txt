# One GoogleTest executable per folder; ctest labels follow the folder
# (unit, regression, stability, fuzz) so `ctest -L unit` runs one kind.
include(GoogleTest)
foreach(kind unit regression stability fuzz)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*.cpp)
  if(sources)
    add_executable(test_${kind} ${sources})
    target_link_libraries(test_${kind} PRIVATE sphlib GTest::gtest GTest::gtest_main)
    target_compile_definitions(test_${kind} PRIVATE
      SPH_BINARY="$<TARGET_FILE:sph>"
      SPH_PYTHON_TOOLS="${CMAKE_SOURCE_DIR}/tools"
      SPH_PYTHON_TESTS="${CMAKE_SOURCE_DIR}/tests/python")
    add_dependencies(test_${kind} sph)
    gtest_discover_tests(test_${kind} PROPERTIES LABELS ${kind} DISCOVERY_TIMEOUT 60
                         WORKING_DIRECTORY ${CMAKE_BINARY_DIR})
  endif()
endforeach()

# The MPI build's checks: scripts under mpirun (tests/mpi/mpi_test.sh).
if(SPH_MPI)
  foreach(case same_sedov3d same_sod3d same_sedov3d_individual same_sod3d_individual rebalance restart
               too_many_ranks unwritable_output arkode pressure_energy scaling_tool)
    add_test(NAME mpi.${case}
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/mpi/mpi_test.sh $<TARGET_FILE:sph> ${case})
    set_tests_properties(mpi.${case} PROPERTIES LABELS mpi TIMEOUT 300)
  endforeach()
endif()

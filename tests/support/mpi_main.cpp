// GoogleTest entry point for Strata's tests: MPI is initialised around the tests (parallel HDF5
// and the communicator wrapper need it); only rank 0 reports. A program whose tests all passed but
// some were not run (not_run.hpp) exits with the status ctest reports as "not run".
#include <gtest/gtest.h>
#include <mpi.h>

#include "not_run.hpp"
#include "strata/core/log.hpp"

int main(int argc, char** argv) {
  MPI_Init(&argc, &argv);
  int rank = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  strata::log::set_rank(rank);
  strata::log::set_quiet(true);
  ::testing::InitGoogleTest(&argc, argv);
  if (rank != 0) {
    auto& listeners = ::testing::UnitTest::GetInstance()->listeners();
    delete listeners.Release(listeners.default_result_printer());
  }
  int status = RUN_ALL_TESTS();
  if (status == 0 && strata::test::not_run_count() > 0) status = strata::test::kNotRunStatus;
  MPI_Finalize();
  return status;
}

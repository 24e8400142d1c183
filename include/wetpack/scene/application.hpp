// The wetpack application: reads every option, sets up the sample and runs the scene.
#pragma once
#include <mpi.h>

namespace wetpack::scene {

/// Runs wetpack as the options database describes; returns the process exit status.
/// Throws InputError for bad input (main prints one line and exits with status 2).
int run_application(MPI_Comm comm);

} // namespace wetpack::scene

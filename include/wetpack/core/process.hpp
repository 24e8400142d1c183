// Helper processes (the plotting script) started from an argument vector with posix_spawn:
// no shell ever sees a user-supplied string (an -output_dir such as "x';touch PWNED;'" is
// just a directory name).
#pragma once
#include <string>
#include <vector>

namespace wetpack {

/// Runs argv[0] (an absolute path; no PATH search) with the arguments argv[1..], its standard
/// input, output and error on /dev/null, and waits for it. Returns its exit status, or -1
/// when it could not be started or ended by a signal.
int run_process(const std::vector<std::string>& argv);

} // namespace wetpack

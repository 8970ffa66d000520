#pragma once

// Process-level threading policy of the command-line programs.
//
// The metrics run many short OpenMP regions per frame next to Embree's TBB thread pool. With
// OpenMP's default wait policy, threads that reach a barrier spin for a while before sleeping; on a
// machine whose cores are busy with anything else (another job, a build, TBB's own workers) the
// spinning threads take the cores from the ones doing the work. Measured on the 2-core development
// machine under load: the tiny subset took 36.9 s with 2 threads, 10.4 s with 1 thread and 9.2 s
// with 2 threads and OMP_WAIT_POLICY=passive. libgomp reads the policy once, before main() runs,
// so it cannot be changed from inside the process.

namespace ssme {

// If OMP_WAIT_POLICY is not set, sets it to PASSIVE and re-executes the program (same argv) so that
// libgomp starts with it; a user's explicit OMP_WAIT_POLICY (e.g. ACTIVE on a dedicated machine) is
// left alone. Call first thing in main(). Returns normally if the policy is already set or the
// re-exec is not possible (then the program runs with the default policy).
void UsePassiveOpenMpWaitPolicy(char** argv);

}  // namespace ssme

// How much memory this process may use: the machine's physical memory, or less where a
// cgroup limits it (a container, a Slurm job's cgroup), whichever cgroup version the machine
// runs. What edac train checks a learner's estimate against, and edac sweep a run's.
#pragma once
#include <string>

namespace edac {

// Physical memory, lowered by the memory limit of this process's own cgroup and of each of
// its ancestors: cgroup v2's memory.max, v1's memory.limit_in_bytes (read from
// /proc/self/cgroup's path under the mounted hierarchy, or the mount itself where a cgroup
// namespace shows only that).
double usable_memory_bytes();

// The same from other files: `bytes` lowered by the limits that `proc_self_cgroup` (the text
// of /proc/self/cgroup) names under `cgroup_root` (/sys/fs/cgroup). For the tests.
double cgroup_limited_bytes(double bytes, const std::string& proc_self_cgroup, const std::string& cgroup_root);

}  // namespace edac

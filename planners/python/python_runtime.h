#pragma once
// The Python interpreter inside a C++ process (issue 21). run_experiment starts one interpreter,
// on first use, for every Python planner of the process; inside a python3 process (the
// merge_bench module) the host's interpreter is used as it is.

namespace merge::python {

/// Starts the interpreter unless one is running (thread-safe, once per process), puts the
/// merge_bench package folder of this build on sys.path and releases the GIL, so that any thread
/// may take it (pybind11::gil_scoped_acquire) for a planning call. When this process started the
/// interpreter, fork() (run_experiment --isolate) takes the GIL around the fork from a thread
/// that does not hold it, so the child gets a consistent interpreter; forks from Python code
/// (os.fork, subprocess) are left to Python's own handling. The interpreter is never finalised:
/// Python objects may still be owned by planners at exit.
void EnsureInterpreter();

}  // namespace merge::python

#include "planners/python/python_runtime.h"

#include <pthread.h>

#include <mutex>

#include <pybind11/embed.h>

namespace py = pybind11;

namespace merge::python {
namespace {

// The GIL state taken by the fork handlers (one fork at a time holds it).
PyGILState_STATE g_fork_gil;
bool g_fork_took_gil = false;

void BeforeFork() {
  if (!Py_IsInitialized() || PyGILState_Check() != 0) return;  // Python forks itself
  g_fork_gil = PyGILState_Ensure();
  PyOS_BeforeFork();
  g_fork_took_gil = true;
}

void AfterForkParent() {
  if (!g_fork_took_gil) return;
  g_fork_took_gil = false;
  PyOS_AfterFork_Parent();
  PyGILState_Release(g_fork_gil);
}

void AfterForkChild() {
  if (!g_fork_took_gil) return;
  g_fork_took_gil = false;
  PyOS_AfterFork_Child();
  // Release the GIL but keep this thread's state. The child has no other thread state left
  // (PyOS_AfterFork_Child dropped them, the main thread's included), and CPython 3.11 hands the
  // next new one the interpreter's preallocated initial state, still marked initialised:
  // deleting ours here made the run's first GIL acquisition abort ("init_threadstate: thread
  // state already initialized").
  PyEval_SaveThread();
}

}  // namespace

void EnsureInterpreter() {
  static std::once_flag once;
  std::call_once(once, [] {
    if (Py_IsInitialized()) return;  // inside python3: its interpreter and its GIL handling
    // No signal handlers: Ctrl-C stays run_experiment's.
    py::initialize_interpreter(/*init_signal_handlers=*/false);
    {
      py::list path = py::module_::import("sys").attr("path");
      path.insert(0, MERGE_PYTHON_PACKAGE_DIR);
    }
    pthread_atfork(&BeforeFork, &AfterForkParent, &AfterForkChild);
    PyEval_SaveThread();  // release the GIL: planning calls take it on their own threads
  });
}

}  // namespace merge::python

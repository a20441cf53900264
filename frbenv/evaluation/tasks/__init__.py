"""The benchmark tasks (issue 30): versioned problems with fixed training and held-out contexts,
fidelities with a nominal and a measured cost, and a shipped reference (docs/tasks.md).

* `Task` (`frbenv.evaluation.tasks.problem`): the problem object, ``objective(x,
  fidelity=..., context=...)``, ``reference(context)``, ``reset(seed)``, ``normalised_score``;
* `TASKS`, `TaskSpec` (`frbenv.evaluation.tasks.specs`): the definitions;
* `ReferenceTable` (`frbenv.evaluation.tasks.table`): the steady tasks' tables and the
  ``tabular`` fidelity's interpolation.

The Gymnasium environments of the tasks are registered by `frbenv.envs` under the same ids.
"""
from frbenv.evaluation.tasks.problem import Task
from frbenv.evaluation.tasks.specs import TASKS, TaskSpec, task_spec
from frbenv.evaluation.tasks.table import ReferenceTable

__all__ = ["TASKS", "ReferenceTable", "Task", "TaskSpec", "task_spec"]

"""nbgrader settings for the imu-lab notebooks: copy this file into your nbgrader course folder.

The instructor notebooks carry nbgrader's cell metadata and ``### BEGIN SOLUTION`` /
``### END SOLUTION`` markers, so ``nbgrader generate_assignment`` works on them directly
(put each notebook in ``source/<assignment>/``, with ``data/`` and the ``imu_lab`` package
installed where the students' kernels run). These stubs make nbgrader's student version the
same as ``python course.py student``'s: the solution cell says it is the student's turn and keeps
its self-check, which prints "not done yet" instead of stopping the notebook with nbgrader's
default ``raise NotImplementedError()``. (nbgrader keeps the worked-solution text's cell, a
"manually graded answer" worth 0 points, with the text stub in it.)
"""

c = get_config()  # noqa: F821 - nbgrader defines get_config when it reads this file

c.ClearSolutions.code_stub = {
    "python": "# Your turn: write your solution here, or in the exercise cell above (replace its ...),\n"
              "# then run the self-check.",
}
c.ClearSolutions.text_stub = "*Your turn: write your answer here.*"

"""The convergence report of a run: a Markdown table and the paper's Fig. 7a–c as PNG files.

    report --bag DIR [--namespace /wrist] [--run N] [--sample-period S] --output OUT
    report --json FILE --output OUT

Sources: a rosbag2 bag with the trial topics of one joint stack (``bag_reader``: results and
time series of one of its runs), or an ``experiment`` JSON report (``json_reader``: the
per-trial table only, no time series, so only Fig. 7c).

Output in ``OUT/``: ``report.md`` (``markdown``: the run, a summary, the table of trials, links
to the figures) and the figures ``fig7a_tracking.png``, ``fig7b_error.png`` and
``fig7c_convergence.png`` (``figures``).

Errors (missing or corrupt bag or JSON, no trial topics) exit with status 2 and one line
(``cli``). ``trials`` holds what a report shows: the trials of one run.
"""

"""The README's by-hand recipe runs as written, in a fresh shell: four node processes started
in the background, a run followed to its end by ``run_client``, every node stopped with SIGINT.

The test takes the recipe's block from README.md and changes only what a test must: the ROS
domain (the one reserved for this session), the number of trials and where the run's files go.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import signal
import subprocess
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.integration
ROOT = Path(__file__).resolve().parents[3]
BEGIN, END = "<!-- by-hand recipe", "<!-- end of by-hand recipe -->"
TRIALS = 2
#: s: the longest the recipe may take (about a minute on a quiet two-core machine).
RECIPE_TIMEOUT = 600


def readme_recipe() -> str:
    text = (ROOT / "README.md").read_text()
    block = text[text.index(BEGIN):text.index(END)]
    (script,) = re.findall(r"```bash\n(.*?)```", block, re.S)
    return script


def run_in_own_session(script: str, home: Path) -> subprocess.CompletedProcess:
    """``script`` in a fresh bash, in a session of its own: if it has not ended within
    ``RECIPE_TIMEOUT``, every process of that session (the nodes it started in the background
    too, not only the shell) is stopped with SIGINT, then killed, before the test fails: none
    is left on the session's domain for the next test."""
    shell = subprocess.Popen(["bash", "-c", script], cwd=ROOT, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True, start_new_session=True,
                             env={"PATH": "/usr/local/bin:/usr/bin:/bin", "HOME": str(home)})
    try:
        stdout, stderr = shell.communicate(timeout=RECIPE_TIMEOUT)
    except subprocess.TimeoutExpired:
        for sig, wait in ((signal.SIGINT, 10.0), (signal.SIGKILL, 5.0)):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(shell.pid, sig)
            with contextlib.suppress(subprocess.TimeoutExpired):
                shell.wait(wait)
        stdout, stderr = shell.communicate()
        with contextlib.suppress(ProcessLookupError):  # a node that outlived the shell
            os.killpg(shell.pid, signal.SIGKILL)
        pytest.fail(f"the recipe did not end within {RECIPE_TIMEOUT} s:\n{stdout[-3000:]}"
                    f"{stderr[-3000:]}")
    return subprocess.CompletedProcess(shell.args, shell.returncode, stdout, stderr)


@pytest.mark.timeout(RECIPE_TIMEOUT + 120)
def test_the_readme_recipe_runs_a_learning_run_and_stops_every_node(ros_domain, tmp_path):
    script = readme_recipe()
    for old, new in ((r"ROS_DOMAIN_ID=\d+", f"ROS_DOMAIN_ID={ros_domain}"),
                     (r"--repetitions \d+", f"--repetitions {TRIALS}"),
                     (r"runs/by_hand", str(tmp_path / "by_hand"))):
        script, count = re.subn(old, new, script)
        assert count, f"the recipe no longer has {old!r}"
    # A fresh shell: nothing of this test process' environment (its venv, its ROS settings).
    done = run_in_own_session(script, tmp_path)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    lines = done.stdout.splitlines()
    trials = [line for line in lines if line.startswith("trial ")]
    assert len(trials) == TRIALS, done.stdout
    assert re.search(r"^run [0-9a-f]{16}: finished$", done.stdout, re.M), done.stdout

    # The ILC persisted the learned table where the recipe said, and the bag was closed.
    tables = list((tmp_path / "by_hand" / "tables").glob("*.json"))
    assert len(tables) == 1 and json.loads(tables[0].read_text())
    bag = tmp_path / "by_hand" / "bag"
    assert (bag / "metadata.yaml").is_file()
    with AnyReader([bag]) as reader:
        results = [c for c in reader.connections if c.topic == "/trial_result"]
        assert sum(1 for _ in reader.messages(connections=results)) == TRIALS

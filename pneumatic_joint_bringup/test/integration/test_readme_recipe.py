"""The README's by-hand recipe runs as written, in a fresh shell: four node processes started
in the background, a run followed to its end by ``run_client``, every node stopped with SIGINT.

The test takes the recipe's block from README.md and changes only what a test must: the ROS
domain (the one reserved for this session), the number of trials and where the run's files go.
"""

from __future__ import annotations

import json
import re
import subprocess
from pathlib import Path

import pytest
from rosbags.highlevel import AnyReader

pytestmark = pytest.mark.integration
ROOT = Path(__file__).resolve().parents[3]
BEGIN, END = "<!-- by-hand recipe", "<!-- end of by-hand recipe -->"
TRIALS = 2


def readme_recipe() -> str:
    text = (ROOT / "README.md").read_text()
    block = text[text.index(BEGIN):text.index(END)]
    (script,) = re.findall(r"```bash\n(.*?)```", block, re.S)
    return script


def test_the_readme_recipe_runs_a_learning_run_and_stops_every_node(ros_domain, tmp_path):
    script = readme_recipe()
    for old, new in ((r"ROS_DOMAIN_ID=\d+", f"ROS_DOMAIN_ID={ros_domain}"),
                     (r"--repetitions \d+", f"--repetitions {TRIALS}"),
                     (r"runs/by_hand", str(tmp_path / "by_hand"))):
        script, count = re.subn(old, new, script)
        assert count, f"the recipe no longer has {old!r}"
    # A fresh shell: nothing of this test process' environment (its venv, its ROS settings).
    done = subprocess.run(["bash", "-c", script], cwd=ROOT, capture_output=True, text=True,
                          timeout=300, env={"PATH": "/usr/local/bin:/usr/bin:/bin",
                                            "HOME": str(tmp_path)})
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

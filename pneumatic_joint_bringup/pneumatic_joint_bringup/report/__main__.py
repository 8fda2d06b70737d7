"""``python -m pneumatic_joint_bringup.report``: the ``report`` command."""

import sys

from pneumatic_joint_bringup.report.cli import main

sys.exit(main())

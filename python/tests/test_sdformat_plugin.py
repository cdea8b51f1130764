"""libsdformat is opened on the first SDFormat load, not by `import clutterfly` (the plugin,
src/clutterfly/environment/sdf_plugin.h). Checked in a fresh interpreter against the process's
own memory map (/proc/self/maps)."""

import os
import subprocess
import sys

SCRIPT = r"""
import sys
import clutterfly

def mapped(name):
    with open("/proc/self/maps") as f:
        return any(name in line for line in f)

assert mapped("_clutterfly"), "the extension is not in /proc/self/maps"
print("after import:", mapped("libsdformat"), mapped("libignition-math"), mapped("libclutterfly_sdformat"))
env = clutterfly.load_environment(sys.argv[1])
print("obstacles:", [o.name for o in env.obstacles])
print("after load:", mapped("libsdformat"), mapped("libignition-math"), mapped("libclutterfly_sdformat"))
"""

BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.8"><model name="m"><static>true</static><link name="l">
<collision name="c"><pose>0.5 0 0 0 0 0</pose><geometry><box><size>0.2 0.3 0.4</size></box></geometry></collision>
</link></model></sdf>
"""


def test_import_does_not_load_libsdformat_and_an_sdf_file_does(tmp_path):
    path = tmp_path / "box.sdf"
    path.write_text(BOX_SDF)
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(path)], capture_output=True, text=True,
                         env=dict(os.environ), timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert lines[0] == "after import: False False False"
    assert lines[1] == "obstacles: ['m::l::c']"
    assert lines[2] == "after load: True True True"

"""libsdformat and assimp are opened on the first SDFormat or mesh load, not by `import
clutterfly` (the loader plugins, src/clutterfly/environment/plugin_loader.h). Checked in a fresh
interpreter against the process's own memory map (/proc/self/maps)."""

import os
import subprocess
import sys

from conftest import SOURCE_DIR

SCRIPT = r"""
import sys
import clutterfly

def mapped(name):
    with open("/proc/self/maps") as f:
        return any(name in line for line in f)

assert mapped("_clutterfly"), "the extension is not in /proc/self/maps"
def report(when):
    print(when, mapped("libsdformat"), mapped("libignition-math"), mapped("libclutterfly_sdformat"),
          mapped("libassimp"), mapped("libclutterfly_assimp"))

report("after import:")
env = clutterfly.load_environment(sys.argv[1])
print("obstacles:", [o.name for o in env.obstacles])
report("after the world:")
mesh = clutterfly.load_environment(sys.argv[2])
print("mesh obstacles:", len(mesh.obstacles) > 0)
report("after the mesh:")
"""

BOX_SDF = """<?xml version="1.0"?>
<sdf version="1.8"><model name="m"><static>true</static><link name="l">
<collision name="c"><pose>0.5 0 0 0 0 0</pose><geometry><box><size>0.2 0.3 0.4</size></box></geometry></collision>
</link></model></sdf>
"""


def test_import_loads_neither_libsdformat_nor_assimp_and_their_files_do(tmp_path):
    path = tmp_path / "box.sdf"
    path.write_text(BOX_SDF)
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(path), str(SOURCE_DIR / "data/meshes/ell.obj")],
                         capture_output=True, text=True, env=dict(os.environ), timeout=120)
    assert run.returncode == 0, run.stderr
    assert run.stdout.splitlines() == [
        "after import: False False False False False",
        "obstacles: ['m::l::c']",
        "after the world: True True True False False",
        "mesh obstacles: True",
        "after the mesh: True True True True True",
    ]

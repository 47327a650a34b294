"""The installed package works from its documented site-packages path, with the installed data
(docs/python.md, "Build, import, install")."""

import os
import subprocess
import sys
import sysconfig

from conftest import build_dir


def test_install_and_import(tmp_path):
    prefix = tmp_path / "prefix"
    subprocess.run(["cmake", "--install", str(build_dir()), "--prefix", str(prefix)], check=True,
                   capture_output=True)
    version = sysconfig.get_python_version()
    site = prefix / "lib" / f"python{version}" / "site-packages"
    assert (site / "phasesync" / "__init__.py").is_file()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PHASESYNC_DATA_DIR")}
    env["PYTHONPATH"] = str(site)
    code = ("import phasesync; b = phasesync.MotionBank.paper(phasesync.default_gait_csv()); "
            "print(phasesync.__file__); print(phasesync.data_dir()); print(b.num_variants)")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=tmp_path, check=True,
                         capture_output=True, text=True).stdout.splitlines()
    assert out[0].startswith(str(site))
    assert out[1] == str(prefix / "share" / "phasesync" / "data")
    assert out[2] == "17"

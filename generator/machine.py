"""What a compiled build is tied to on this machine (no heavy imports: the loader uses it too).

Builds are compiled with -march=native by default, so their code may use instructions only this
processor family has. The CPU fingerprint goes into the build key (a build made on another CPU
is rebuilt by ``generator.load``) and is checked again when a build folder is loaded directly,
so a copied build fails with a clear message instead of crashing on an illegal instruction.
"""

from __future__ import annotations

import hashlib
import os
import platform
from functools import lru_cache
from pathlib import Path


@lru_cache(maxsize=1)
def cpu_fingerprint() -> str:
    """A short hash of the processor's model and instruction-set flags."""
    # os.uname, not platform.processor(): that runs `uname -p` in a subprocess on Linux
    text = f"{os.uname().machine} {platform.system()}"
    try:
        info = Path("/proc/cpuinfo").read_text()
    except OSError:
        info = ""
    keep = [line for line in info.splitlines()
            if line.split(":")[0].strip() in ("vendor_id", "model name", "flags", "Features",
                                              "CPU implementer", "CPU part")]
    text += "\n".join(dict.fromkeys(keep))  # one copy of each line (all cores alike)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def is_native_build(cflags: str) -> bool:
    """True when the flags tie the code to the building machine's processor."""
    return any(flag in ("-march=native", "-mcpu=native") for flag in cflags.split())

"""The CPU the tools' timings ran on, for their reports (shared by the tools/ scripts)."""

from __future__ import annotations

import platform


def cpu_model() -> str:
    """`model name` of /proc/cpuinfo, else `platform.processor()`, else "unknown"."""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"

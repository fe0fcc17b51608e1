"""Describe the machine a benchmark ran on, the same way in every bench script."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def cpu_model() -> str:
    """Return the CPU's model name (from /proc/cpuinfo where it exists)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def describe(device: str = "cpu") -> str:
    """Return `CPU model, N cores (nproc), python X` and, for a CUDA device, the card."""
    text = f"{cpu_model()}, {os.cpu_count()} cores (nproc), python {platform.python_version()}"
    if device.startswith("cuda"):
        import warp as wp

        text += f"; {device}: {wp.get_device(device).name}"
    return text

"""harness.provenance.cpu_description: the CPU identity that cost results and the gate's cost baselines carry.

A software rasterizer's cost ratios move with the CPU (the same tree: LRSM / VCT 1.19x on one 2-core machine,
0.72x on an AMD EPYC), and a VM may report only "AMD EPYC", so the x86 family and model are part of it.
"""
from __future__ import annotations

import os

from harness.provenance import cpu_description

EPYC = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 25
model\t\t: 1
model name\t: AMD EPYC
stepping\t: 1

processor\t: 1
vendor_id\t: AuthenticAMD
cpu family\t: 23
model\t\t: 49
model name\t: AMD EPYC 7B12
"""


def test_model_family_and_cores_from_the_first_processor():
    cores = os.cpu_count()
    assert cpu_description(EPYC) == f"AMD EPYC (family 25 model 1, {cores} logical cores)"
    # another generation that reports the same name is another machine
    other = EPYC.replace("cpu family\t: 25", "cpu family\t: 23", 1)
    assert cpu_description(other) != cpu_description(EPYC)


def test_without_x86_numbers_the_name_alone():
    arm = "processor\t: 0\nmodel name\t: ARMv8 Processor rev 1 (v8l)\nBogoMIPS\t: 50.00\n"
    assert cpu_description(arm) == f"ARMv8 Processor rev 1 (v8l) ({os.cpu_count()} logical cores)"
    assert cpu_description("").endswith(f"({os.cpu_count()} logical cores)")  # nothing readable: never raises

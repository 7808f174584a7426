"""The tiny campaign the campaign, store and worker tests run: two objects, one small range, one
trial per cell, both default strategies, a short hold and shake (four trials); and its short
variant."""

from pathlib import Path

TINY = """\
objects: [sphere_d72, cuboid_50x50x100]
strategies: [force_coordination, adaptive]
trials_per_cell: 1
seed: 11
ranges:
  - {name: small, shift_min_mm: 0, shift_max_mm: 4, angle_max_deg: 3}
trial_time_limit_s: 600
scenario:
  controller: {approach_speed_mm_s: 10.0}
  sequence: {hold_s: 0.2, shake_mm: 5.0, lift_mm: 40.0}
"""

SHORT = TINY.replace("lift_mm: 40.0}", "lift_mm: 40.0, pregrasp_timeout_s: 0.5}")
"""The tiny campaign whose trials give up 0.5 s into the pre-grasp (1.5 s simulated, a few
seconds a trial instead of about 40): real trials, run to their end through the default runner,
for the tests of what a campaign does with its trials (resume, backends) rather than of the
trials."""


def write_campaign(folder: Path, text: str = TINY, name: str = "tiny.yaml") -> Path:
    """Write the campaign ``text`` to ``folder/name``; its path."""
    path = folder / name
    path.write_text(text)
    return path

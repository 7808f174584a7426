"""Paper experiment 1: the Φ72 mm sphere off by (15, -10) mm, force coordination vs adaptive.

    python examples/sphere_finger_compensation.py
"""

from _compare import compare

if __name__ == "__main__":
    compare("sphere_finger", baseline="force_coordination")

"""Paper experiment 2: the Φ72 mm sphere off by (25, -10) mm, force coordination vs adaptive.

    python examples/sphere_arm_compensation.py
"""

from _compare import compare

if __name__ == "__main__":
    compare("sphere_arm", baseline="force_coordination")

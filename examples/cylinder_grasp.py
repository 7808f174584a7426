"""Paper experiment 3: the Φ40 x 200 mm cylinder off by (-12, -10) mm, impedance vs adaptive.

    python examples/cylinder_grasp.py
"""

from _compare import compare

if __name__ == "__main__":
    compare("cylinder", baseline="impedance")

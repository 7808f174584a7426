"""Paper experiment 4: the 31 x 62 x 100 mm block off by (-5, 5) mm and 30 deg, impedance vs
adaptive (the arm turns first, then a second pre-grasp finds the position).

    python examples/block_angle_compensation.py
"""

from _compare import compare

if __name__ == "__main__":
    compare("block", baseline="impedance")

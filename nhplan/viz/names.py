"""What the faces call the inverses, and their colours (plots and the animation page), without
importing matplotlib or meshcat."""

from __future__ import annotations

#: matplotlib colour of each inverse's lines
COLORS = {"dc": "tab:blue", "pinv": "tab:red"}
#: the inverses' names, as in the paper
LABELS = {"dc": "J#DC (dynamically consistent)", "pinv": "J#P (pseudoinverse)"}

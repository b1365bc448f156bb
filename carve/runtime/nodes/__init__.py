"""Node runners: the tick semantics of each BT.CPP node type, one family per module."""

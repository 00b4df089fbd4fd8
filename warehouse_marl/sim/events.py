"""Per-agent per-step event bit flags (uint8 [B, N]): the only sim output the rewards read."""

REACHED = 1
PICKED = 2
DELIVERED = 4
RETURNED = 8
DROPPED_UNDELIVERED = 16

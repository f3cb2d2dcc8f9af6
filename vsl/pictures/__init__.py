"""Pictures of what was learned and matched: overlays and their drawing primitives.

Above learning; nothing below imports it.
"""

"""The robot: an asyncio pipeline over device drivers, tag detection, the particle filter,
the waypoint procedure of thesis chapter 5, and MCAP/Rerun recording.

``runtime`` may import ``codec`` and ``placement``; never the other way round.
"""

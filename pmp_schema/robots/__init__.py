"""Bodies: loaders for the iCub, any example-robot-data robot and any URDF; tools attached to effectors."""

from pmp_schema.robots.body import Body
from pmp_schema.robots.example_robots import available_robots, example_robot, icub, robots_dir
from pmp_schema.robots.tools import Tool, attach, available_tools, tool
from pmp_schema.robots.urdf_loader import from_urdf

__all__ = [
    "Body", "Tool", "attach", "available_robots", "available_tools", "example_robot", "from_urdf", "icub",
    "robots_dir", "tool",
]

"""Bundled URDF files (installed as the package ``adaptive_rfpt._robot_files``)."""

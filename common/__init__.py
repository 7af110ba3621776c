"""Shared kernel of dockassist: frames, small geometry types, errors and the config loader.

Every stage may import `common`; `common` imports no stage.
"""

"""Shared by the tests of every assist/ sub-package. pytest puts this folder on sys.path when it
loads this file, so the tests in the sub-folders import the known-geometry fixtures of
`intent_fixtures.py` by name."""

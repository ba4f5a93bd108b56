"""Tests of cummins.timedomain."""

"""Synthetic buildings and scans: ground truth for tests, the demo and benchmarks."""

from snapwright.synth.buildings import BUILDING_TYPES, make_building
from snapwright.synth.scan import SCANNER_MODES, ScanSettings, simulate_scan

__all__ = ["BUILDING_TYPES", "make_building", "SCANNER_MODES", "ScanSettings", "simulate_scan"]

"""Read what a foamcases case wrote, measure the swirling flow, draw and report."""

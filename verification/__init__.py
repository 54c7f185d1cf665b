"""Verification suite: cases, comparisons V1-V11, reports and the masv command line."""

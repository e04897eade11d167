"""Dataset files (VMRD, L-VMRD), the description grammar and its checker."""

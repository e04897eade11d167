"""Dataset files (VMRD, L-VMRD), scene records and the per-task views of them."""

"""The command-line commands, one module per group; ``hitlgrasp.cli`` puts them together."""

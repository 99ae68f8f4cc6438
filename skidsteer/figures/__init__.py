"""The figures of the commands (PNG, and the self-contained HTML view) with their shared plotting helpers."""

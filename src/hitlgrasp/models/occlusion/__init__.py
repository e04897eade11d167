"""Which of two touching objects lies on the other, read from their pixels (and depth): a pilot, no weights."""

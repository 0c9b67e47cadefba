"""Message <-> core conversions: pure functions, one per direction."""

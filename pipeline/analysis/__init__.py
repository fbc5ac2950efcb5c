"""Pure functions on tables: the gait measured from contacts, energetics, one-at-a-time sweep tables."""

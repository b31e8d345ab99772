"""The discrete model of stepping (paper section 2-3): pure functions and tables over states."""

"""The browser app, background jobs, session files and the CLI. Holds no physics."""

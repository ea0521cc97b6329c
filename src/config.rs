//! The TOML case file: schema, validation and defaults.

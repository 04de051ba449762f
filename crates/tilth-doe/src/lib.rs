//! tilth-doe

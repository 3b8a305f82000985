//! Reading and writing the CSV files of interface.md (sensors, measurements, trajectory),
//! with validation once, at the edge, and errors that name file, line and field.

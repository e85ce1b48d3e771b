//! Examples of cosim; see the folders beside this file.

//! cablebt: the server and the command line's glue. See the README.

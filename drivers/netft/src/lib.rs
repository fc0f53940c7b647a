//! ATI Net F/T driver (work in progress).

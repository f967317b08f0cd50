#if a ## "
#endif

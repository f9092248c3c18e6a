// Placeholder until the command line lands (issue 2 work in progress).
#include <cstdio>
int main() { std::puts("sph: command line not built yet"); return 1; }

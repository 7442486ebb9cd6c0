in float vFacing;
void main() {
    if (vFacing <= 0.0) discard;
}

// A translation unit for the layering probe's libraries.
int encircle_layering_probe() {
  return 0;
}

"""URDFs, generated meshes, world descriptions and maps, installed as package data."""

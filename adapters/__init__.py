"""Adapters connect the film-pip core to worlds: CompILE now; FILM, ALFRED, Kuka and replicas next."""

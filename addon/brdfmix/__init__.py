"""brdfmix: new, realistic materials from databases of measured BRDFs."""

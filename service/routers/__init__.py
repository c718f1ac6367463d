"""The service's routes, one router per part of the API."""
